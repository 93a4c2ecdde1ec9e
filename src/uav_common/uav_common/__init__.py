"""Topic names, QoS, environment and message converters shared by the UAV nodes."""
