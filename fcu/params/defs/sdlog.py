"""Logger parameters (PX4's SDLOG_*)."""

from ..registry import INT32, define

define("SDLOG_MODE", INT32, 0, -1, 2, "", "When the ULog flight log is written",
       group="SD Logging",
       values=((-1, "disabled"), (0, "when armed until disarm (default)"), (1, "from boot until disarm"),
               (2, "from boot until shutdown")))
