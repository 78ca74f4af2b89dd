# execution=paper
action_selection: argmax
shield: naive
temperature: null
