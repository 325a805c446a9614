"""The file formats over the core: atomic writes, CSV / TOML / JSON readers, motion, markers, TRC, model.json, and video reading and writing."""
