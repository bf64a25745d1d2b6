"""The package's exceptions."""


class GeokeepError(RuntimeError):
    """A run, grid or export that failed (the message is the command line's)."""


class ConfigError(GeokeepError, ValueError):
    """A configuration that does not validate.

    ``field`` is the dotted path of the field at fault (``"controller.qp_mpc.horizon"``), or
    None when the error is not one field's (TOML syntax); ``value`` is the value as TOML writes
    it (``"-3"``, ``'"foo"'``), or None.
    """

    def __init__(self, message, field=None, value=None):
        super().__init__(message)
        self.field = field
        self.value = value
