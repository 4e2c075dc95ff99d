# State of the intruder disk, sampled at a fixed simulation-time rate.
# Frame: "bed" (x along the floor, y up, origin at the left wall / periodic seam and the mean floor height).
Header header
bool present             # false before the intruder is inserted (all other fields then zero)
uint32 trial             # trial index (batch runs); 0 for the node
int32 id                 # the intruder's id (Engine ids 0, 1, ...); -1 when not present
float64 x_m              # horizontal position, wrapped into [0, W) [m]
float64 x_unwrapped_m    # horizontal position, periodic images unwrapped [m]
float64 y_m              # centre height above the mean floor [m]
float64 vx_mps           # [m/s]
float64 vy_mps           # [m/s]
float64 theta_rad        # rotation angle [rad]
float64 omega_radps      # angular velocity [rad/s]
float64 diameter_ratio   # d_I / d0 [-]
float64 mass_ratio       # m_I / m0 [-]
float64 bottom_height_m  # y - d_I/2: bottom of the intruder above the mean floor [m]
float64 inserted_at_s    # simulation time at which the intruder was inserted [s]
