"""The model: scenes, the clamped-free operators, the interaction formulas (once each), the guard rails, the filament-PDE interface and its PDEs, and the factory that picks the PDE a scene needs."""
