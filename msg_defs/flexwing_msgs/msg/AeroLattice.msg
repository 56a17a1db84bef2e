# The deformed vortex lattice of one UVLM step, its pressure jumps and the gust at its leading
# edge, frame B: what a viewer draws as the lifting surface (published at viz.rate_hz).
# M = chordwise panels, S = spanwise strips; grid points are row-major [chordwise i][spanwise j],
# i = 0 the leading edge, j = 0 the root; arrays of points are flat [x, y, z, ...].
std_msgs/Header header          # stamp: simulated time t_n of the wing state the lattice is on
uint32 step                     # coupled step index n
uint32 chordwise_panels         # M
uint32 spanwise_panels          # S
float64[] grid                  # 3(M+1)(S+1), m, lattice grid points in B (Eq. 56)
float64[] delta_p               # M S, Pa, pressure jump lower minus upper across each panel (Eq. 55)
float64 dynamic_pressure        # Pa, q of the free stream in this step
float64[3] gust_direction       # unit vector of the gust velocity in B
float64[] gust_w                # S+1, m/s, gust velocity along gust_direction at the leading-edge points
