# Crosswind risk at one station for every configured vehicle class and travel direction, from one
# WindObservation: accident index beta and probability per mode by first-order reliability (FORM) and critical
# wind speeds (Snaebjoernsson, Baker & Sigbjoernsson 2007, eqs. 9-10).
# header.stamp: the stamp of the WindObservation it was computed from.
# header.frame_id: that observation's frame_id (the anemometer's frame), carried through.

std_msgs/Header header
string station_id                       # site identifier
string road_id                          # road or structure identifier

# Inputs actually used (wind already corrected to the vehicles' reference height where configured).
float64 wind_speed_mps                  # mean wind speed U, m/s
float64 wind_speed_sd_mps               # standard deviation of U used in FORM, m/s
float64 gust_speed_mps                  # gust, m/s
float64 wind_from_deg                   # direction the wind blows from, deg clockwise from true north
float64 wind_from_sd_deg                # standard deviation of the direction used in FORM, deg
uint32 wind_quality                     # WindObservation.quality it was computed from
string surface_state                    # dry | wet | snow | ice
string surface_source                   # parameter | sensor | operator | fallback (RoadSurface input rule)
float64 friction                        # mean tyre-road friction coefficient mu (dimensionless)
float64 friction_sd                     # standard deviation of mu
float64 camber                          # road cross-fall e (dimensionless, rise over run)
float64 camber_sd                       # standard deviation of e
string exposure                         # coefficient-set exposure, e.g. flat, embankment, bridge_windward
float64 critical_wind_speed_cap_mps     # search cap for critical wind speeds, m/s

# Risk at each class's assumed vehicle speed, one entry per class and direction (class-major).
VehicleRisk[] risks
# The same over the site's candidate (sign ladder) speeds, so that the advisory only chooses and never recomputes,
# as flat arrays (a subscriber reads each as one array, not as an object per number). Axes: class x direction in
# the order of `risks`, then candidate speed (candidate_speeds_kmh), then mode (candidate_modes): the entry for
# class-direction k (the index in `risks`), speed s and mode m is at (k * n_speed + s) * n_mode + m; the per-speed
# arrays (no mode axis) at k * n_speed + s.
float64[] candidate_speeds_kmh          # candidate vehicle speeds, km/h, ascending
string[] candidate_modes                # ModeRisk.name of each position on the mode axis
uint8[] candidate_mode_codes            # ModeRisk.code of each position on the mode axis
float64[] candidate_critical_wind_speed_mps  # per mode, as ModeRisk.critical_wind_speed_mps
float64[] candidate_beta                # per mode, accident index, as ModeRisk.beta
float64[] candidate_probability         # per mode, Phi(-beta), as ModeRisk.probability
float64[] candidate_yaw_angle_deg       # per speed, as VehicleRisk.yaw_angle_deg
float64[] candidate_effective_air_speed_mps  # per speed, as VehicleRisk.effective_air_speed_mps
uint8[] candidate_governing_mode        # per speed, as VehicleRisk.governing_mode
float64[] candidate_system_beta         # per speed, as VehicleRisk.system_beta
float64[] candidate_system_probability  # per speed, as VehicleRisk.system_probability
