# The learned planners' lifelong execution (pibt_distance) under the guidance of
# pibt_highways_window: window traffic prices and the map's highways (highway_weight 2).
defaults: [pibt_distance_traffic_window]
highway_weight: 2.0
