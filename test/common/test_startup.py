"""fara_common.ros.startup: rclpy's start-up exceptions, as rclpy itself words them, become one
line that names the parameter and the rule; anything else is left to its traceback.

The exceptions are built with rclpy's own constructors, given what ``Node`` gives them (the
expected type's ``.name``; the range reasons are ``Node``'s texts, copied from rclpy 7.1.6's
``node.py``, for floats and for integers), so a change of the constructors' wording fails here,
not in front of a user. A change of ``Node``'s range texts would not fail here; the nodes'
own validation names a range before rclpy's descriptors see a value
(test/ros/test_startup_errors.py)."""

from __future__ import annotations

from rclpy.exceptions import (
    InvalidParameterTypeException,
    InvalidParameterValueException,
    ParameterUninitializedException,
)
from rclpy.parameter import Parameter

from fara_common.errors import DomainError
from fara_common.ros.startup import describe_startup_error


def test_a_type_error_names_both_types_and_the_int_for_double_hint() -> None:
    exc = InvalidParameterTypeException(Parameter('dt_s', value=1), Parameter.Type.DOUBLE.name)
    assert describe_startup_error(exc) == (
        'parameter dt_s: 1 is an integer, the parameter takes a double (write 1.0)')
    exc = InvalidParameterTypeException(Parameter('mode', value=3), Parameter.Type.STRING.name)
    assert describe_startup_error(exc) == (
        'parameter mode: 3 is an integer, the parameter takes a string')


def test_a_range_rejection_gives_the_interval() -> None:
    reason = 'Parameter rho1 out of range. Min: 0.5, Max: 1.0, value: 0.4'  # Node, floats
    exc = InvalidParameterValueException('rho1', 0.4, reason)
    assert describe_startup_error(exc) == (
        'parameter rho1 = 0.4 rejected: the value must lie in [0.5, 1.0]')
    reason = 'Parameter q out of range Min: 3, Max: 99, value: 1'  # Node, integers: no period
    exc = InvalidParameterValueException('q', 1, reason)
    assert describe_startup_error(exc) == 'parameter q = 1 rejected: the value must lie in [3, 99]'


def test_another_rejection_keeps_its_reason() -> None:
    exc = InvalidParameterValueException('joints', ['a', 'a'], 'joint names must be distinct')
    assert describe_startup_error(exc) == (
        "parameter joints = ['a', 'a'] rejected: joint names must be distinct")


def test_an_uninitialized_parameter_says_what_to_give() -> None:
    line = describe_startup_error(ParameterUninitializedException('joints'))
    assert line is not None and line.startswith('parameter joints has no value')


def test_the_project_s_domain_error_is_one_line_and_a_programming_error_is_none() -> None:
    assert describe_startup_error(DomainError('q must be odd,\n  got 4')) == 'q must be odd, got 4'
    assert describe_startup_error(KeyError('x')) is None
