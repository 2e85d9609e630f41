"""Not outside the geofence (PX4's geofenceCheck: "Vehicle outside geofence"), while GF_ACTION is set."""


def check(c, t_us):
    st = c.bus.geofence_status
    if st.breached and st.action != 0:
        return "vehicle outside the geofence"
    return None
