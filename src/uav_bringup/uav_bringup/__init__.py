"""Mission orchestrator, bag and topic tools for the UAV guidance stack."""
