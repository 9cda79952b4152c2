"""MuJoCo hardware simulator of the Juggler arms: physics, balls, stereo cameras, ground truth."""
