# execution=pibt
action_selection: argmax
shield: pibt
temperature: null
