"""The hump designer: hump shapes that calm cars and spare the neighbours."""
