# pibt_traffic_window on a guidance graph read off the map (highway_weight 2: a move against its
# lane's direction costs 2 more; lanes alternate over the map's aisles, tokf.world.guidance
# highway_against): opposite flows keep to alternate aisles instead of meeting head on in
# aisles one cell wide. Known offline with the map, read in each robot's window: decentralized.
# p chosen on LoRR problems generated on the round's maps (docs/selection.md).
defaults: [pibt_traffic_window]
highway_weight: 2.0
