"""The core every stage shares: the biped (skeleton), motion and kinematics, phases and contacts, filters, the term language, errors."""
