"""Ways of turning the field into a moving direction (eq. 4 and its alternatives)."""
