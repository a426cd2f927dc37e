"""VRM avatars (VRM 1.0 `VRMC_vrm` and VRM 0.x `VRM`): reading them as an entity's model,
and writing VRM Animation. Each module says what it does; nothing is imported here."""
