# The learned planners' lifelong execution (pibt_distance: log-probabilities minus 2 x each
# move's distance home) with that distance under traffic prices (traffic_weight 4, as
# pibt_traffic; tokf.world.guidance). policy=pibt under it moves as under pibt_traffic.
defaults: [pibt_distance]
traffic_weight: 4.0
