"""VRM: avatars in (`read`), VRM Animation out (`animation`), and what both share
(`bones`: the VRM 1.0 humanoid names and hierarchy, the T-pose)."""
