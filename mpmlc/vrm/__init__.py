"""VRM: avatars in (`read`, `body`, `avatar`: a .vrm as an entity's model), VRM Animation
out (`animation`), and what both share (`bones`: the VRM 1.0 humanoid names and
hierarchy, the T-pose)."""
