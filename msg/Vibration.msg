# What the container does: latched, republished on every applied change (a step, a ramp's
# start and end, a protocol step), so a bag records what was applied and when.
Header header                    # stamp: the simulated time of the change
float64 frequency_hz             # f [Hz] (during a chirp: the instantaneous frequency)
float64 gamma                    # Gamma = A (2 pi f)^2 / g [-]
float64 amplitude_m              # A [m]
float64 horizontal_amplitude_m   # A_x [m] of x_c = A_x sin(2 pi f_x t + phi_x)
float64 horizontal_frequency_hz  # f_x [Hz]
bool ramping                     # a protocol ramp is in progress
int32 protocol_step              # index of the protocol step last started; -1: none
uint32 protocol_steps            # steps of the running protocol; 0: none
uint64 changes                   # count of changes applied since the start
