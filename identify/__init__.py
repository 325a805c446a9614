"""PySINDy identification of the per-DOF reduced models (issue 4); no OpenCV or GL here."""
