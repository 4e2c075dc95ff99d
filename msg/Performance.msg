# Engine performance, published about once per wall-clock second.
Header header
float64 real_time_factor        # simulated seconds per wall second over the last report interval
float64 target_real_time_factor # requested factor (<= 0: as fast as possible)
float64 events_per_wall_second
float64 events_per_sim_second
uint64 events_total
uint64 pair_events
uint64 floor_events
uint64 ceiling_events
uint64 wall_events
uint64 cell_crossings
uint64 other_events
uint64 repairs                   # floating-point repairs (overlaps, disks below floor)
uint64 collapse_activations      # collisions made elastic by the collapse rule
bool keeping_up                  # false when the requested real-time factor is not reached
