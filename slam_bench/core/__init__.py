"""Plain data types shared by every layer; no ROS, no I/O."""
