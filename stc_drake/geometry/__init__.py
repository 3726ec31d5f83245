"""Pure geometry, numpy only: the differential-drive base, the support polygon and its
stability twists, convex hulls and the trunk frame's rotation."""
