# PIBT over distances under the traffic prices of what each robot's communication component
# knows (traffic_local) on the map's highways (highway_weight 2: a move against its lane's
# direction costs 2 more; tokf.world.guidance highway_against): decentralized. Chosen on the
# warehouse's marks episodes of seeds 200-207 (the test seeds are 0-127; docs/selection.md).
defaults: [pibt_traffic]
traffic_local: true
highway_weight: 2.0
