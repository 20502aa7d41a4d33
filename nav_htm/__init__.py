"""Nav-HTM (seed 000): learning a navigation route from a teleoperated demonstration with HTM."""
