# The learned planners' lifelong execution (pibt_distance) with each move's distance home under
# the traffic prices of the robot's own 17 x 17 window (traffic_window 8, as
# pibt_traffic_window). policy=pibt under it moves as under pibt_traffic_window.
defaults: [pibt_distance_traffic]
traffic_window: 8
