# One step of a vibration protocol: the ~run_protocol goal's steps (the scene key vibration.protocol
# and the core's vibrobed::ProtocolStep hold the same fields).
# A target left at its "keep" value keeps what the floor does when the step starts.
float64 at_s                     # start, from the protocol's start [s], >= previous at_s + ramp_s
float64 frequency_hz             # target f [Hz]; <= 0: keep (Gamma is kept when only f changes)
float64 gamma                    # target Gamma [-]; < 0: keep (give gamma or amplitude_m)
float64 amplitude_m              # target A [m]; < 0: keep
float64 ramp_s                   # 0: a step (at the next mean crossing); > 0: a ramp (chirp) [s]
float64 horizontal_amplitude_m   # target A_x [m]; < 0: keep
float64 horizontal_frequency_hz  # target f_x [Hz]; <= 0: keep
