"""The two-scale driver: wires model, surface, collector and outer scheme; results store; resume."""
