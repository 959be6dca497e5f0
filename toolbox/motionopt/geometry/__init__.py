"""Collision geometry of a robot: hulls of its collision shapes, candidate pairs, distances."""

from .collision_model import Body, CollisionModel, collision_model

__all__ = ["Body", "CollisionModel", "collision_model"]
