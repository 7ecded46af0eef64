"""Scenario files: the model (frozen dataclasses), the TOML parser, the link to an aircraft, the pilot-model vocabulary."""
