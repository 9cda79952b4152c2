"""Node parameters: the one way our nodes describe what a parameter means.

``ros2 param describe NODE NAME`` shows the text; the nodes declare each parameter with
``self.declare_parameter(name, default, describe('what it is, unit'))``.
"""

from __future__ import annotations

from rcl_interfaces.msg import ParameterDescriptor


def describe(text: str) -> ParameterDescriptor:
    """A parameter descriptor whose description is ``text`` (meaning and unit)."""
    return ParameterDescriptor(description=text)


__all__ = ['describe']
