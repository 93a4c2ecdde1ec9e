"""The runtime side of every node's parameter schema, shared by the four nodes."""

from rcl_interfaces.msg import SetParametersResult


def check_parameters(config, params):
    """
    Validate a runtime parameter change against a schema (``add_on_set_parameters_callback``).

    ``config`` is the node's frozen config dataclass, whose ``updated(changes)`` validates and
    raises ValueError or TypeError naming the bad value. Returns the SetParametersResult: a
    refused change carries the reason, and is never skipped silently.

    """
    try:
        config.updated({p.name: p.value for p in params})
    except (TypeError, ValueError) as err:
        return SetParametersResult(successful=False, reason=str(err))
    return SetParametersResult(successful=True)
