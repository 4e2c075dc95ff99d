# Every disk of the bed, sampled at a fixed simulation-time rate. Frame "bed".
Header header
float64 floor_y_m          # floor height above its mean position [m]
float64 floor_vy_mps       # floor velocity [m/s]
float64 frequency_hz       # f [Hz]
float64 gamma              # dimensionless acceleration Gamma = A (2 pi f)^2 / g [-]
float64 amplitude_m        # A [m]
float64 width_m            # container width W [m]
float64 ceiling_y_m        # ceiling height above the mean floor [m]
bool periodic_x            # true: periodic in x; false: side walls at x = 0 and x = W
int32 intruder_index       # index of the intruder in the arrays, -1 when none
float32[] x_m              # disk centres [m]
float32[] y_m
float32[] vx_mps           # disk velocities [m/s]
float32[] vy_mps
float32[] theta_rad        # rotation angles [rad]
float32[] omega_radps      # angular velocities [rad/s]
float32[] radius_m         # disk radii [m]
