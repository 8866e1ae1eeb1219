"""Problem statements built from setnmpc objects: walls, distances, rewards, planning."""
