"""Errors for users' mistakes: they name the file, the key and what was expected."""


def printable(text, limit=120):
    """Text as it can stand on one line of a terminal: control and format characters escaped."""
    out = "".join(ch if ch.isprintable() else f"\\u{ord(ch):04x}" for ch in str(text))
    return out if len(out) <= limit else out[: limit - 3] + "..."


class SceneError(Exception):
    """A mistake in a scene file (or a path that the physics refuses)."""

    def __init__(self, file, key, message):
        self.file = str(file)
        self.key = printable(key)
        self.message = message
        super().__init__(f"{self.file}: {self.key}: {message}" if key else f"{self.file}: {message}")


class UnprintableError(ValueError):
    """The derivation produced something the C printer has no spelling for (e.g. DiracDelta)."""


class ContactgenError(RuntimeError):
    """Base of the Python API's errors (contactgen.ContactgenError)."""
