# execution=sampled_pibt
action_selection: sample
shield: pibt
temperature: null
