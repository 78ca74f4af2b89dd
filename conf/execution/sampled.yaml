# execution=sampled
action_selection: sample
shield: naive
temperature: null
