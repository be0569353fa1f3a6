"""Reading logs into one canonical form, finding what is wrong with them, writing outputs."""
