"""Backstepping Serret-Frenet path follower, with LSP, L1 and pure pursuit."""
