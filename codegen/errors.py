"""Errors for users' mistakes: they name the file, the key and what was expected."""


class SceneError(Exception):
    """A mistake in a scene file (or a path that the physics refuses)."""

    def __init__(self, file, key, message):
        self.file = str(file)
        self.key = key
        self.message = message
        super().__init__(f"{self.file}: {key}: {message}" if key else f"{self.file}: {message}")
