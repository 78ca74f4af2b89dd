# The learned planners' lifelong execution (pibt_distance) under the guidance of
# pibt_traffic_local_highways: local traffic prices on the map's highways (highway_weight 2).
defaults: [pibt_distance_traffic]
traffic_local: true
highway_weight: 2.0
