"""Closing the loop: angle sensors, the controller protocol and the built-in PID with feedforward."""
