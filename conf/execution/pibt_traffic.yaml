# PIBT over distances under traffic prices (tokf.world.guidance: entering a cell costs 1 + w x its
# recent occupancy plus the recent flow the other way; w = 4): robots spread over the ways home
# of about equal length and run with the flow. w chosen on the warehouse's seeds 200-207 (marks
# episodes; the test seeds are 0-127) and on LoRR problems generated on random-32-32-20
# (docs/selection.md). The prices read every robot's cell and step: live flow counts, global.
defaults: [pibt]
traffic_weight: 4.0
