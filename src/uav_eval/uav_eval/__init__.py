"""Monte Carlo evaluation of the guidance stack: batch encounters, peers side by side."""
