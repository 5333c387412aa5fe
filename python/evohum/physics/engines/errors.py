"""The error an engine raises when it cannot run here."""

__all__ = ["EngineUnavailable"]


class EngineUnavailable(ImportError):
    """The physics engine a configuration names cannot run here (a package is missing
    or too old); the message says what to install."""
