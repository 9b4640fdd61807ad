"""Start-up errors of a node as one line naming the parameter and the rule.

rclpy reports a bad ``-p``/``--params-file`` value with an exception deep in
``declare_parameters`` (a 15-30 line traceback); :func:`describe_startup_error` turns the ones
it raises, and the project's :class:`~fara_common.errors.DomainError`, into one sentence, and
:func:`check_ros_args` reads every ``--params-file`` (and checks each ``-p``) before
``rclpy.init`` so that a missing or malformed file is named with the YAML parser's own words.
Anything else returns None: a programming error keeps its traceback.

rclpy gives these errors no structured fields, so the patterns below follow the wording of
rclpy 7.1.6's messages (pinned in requirements.lock); a text they do not match falls back to
the exception's own first line, and test/common/test_startup.py fails if the wording
changes.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
import re

from fara_common.errors import DomainError

_TYPE_NAMES = {'BOOL': 'a bool', 'INTEGER': 'an integer', 'DOUBLE': 'a double',
               'STRING': 'a string', 'BYTE_ARRAY': 'a byte array', 'BOOL_ARRAY': 'a bool list',
               'INTEGER_ARRAY': 'an integer list', 'DOUBLE_ARRAY': 'a double list',
               'STRING_ARRAY': 'a string list', 'NOT_SET': 'no value'}
_TYPE = re.compile(r"Trying to set parameter '(?P<name>[^']*)' to '(?P<value>.*)' of type "
                   r"'(?P<got>\w+)', expecting type '(?:Type\.)?(?P<want>\w+)'", re.S)
_VALUE = re.compile(r'Invalid parameter value \((?P<value>.*)\) for parameter\. Reason: '
                    r'(?P<reason>.*): (?P<name>[^:]+)$', re.S)
_RANGE = re.compile(r'Parameter \S+ out of range\.? Min: (?P<lo>[^,]+), Max: (?P<hi>[^,]+), '
                    r'value: .*', re.S)
_UNINIT = re.compile(r"The parameter '(?P<name>[^']*)' is not initialized")
_RCL_LOCATION = re.compile(r',? at /\S+:\d+')


class RosArgsError(DomainError):
    """A ``--params-file`` or ``-p`` argument that rcl would refuse."""


def _one_line(text: str) -> str:
    return ' '.join(text.split())


def describe_startup_error(exc: BaseException) -> str | None:
    """One line for a start-up error of a node, or None if ``exc`` is not one."""
    from rclpy.exceptions import (
        InvalidParameterTypeException,
        InvalidParameterValueException,
        ParameterException,
        ParameterUninitializedException,
    )

    text = str(exc)
    if isinstance(exc, DomainError):  # the project's own message names the parameter
        return _one_line(text)
    if isinstance(exc, InvalidParameterTypeException) and (m := _TYPE.search(text)):
        got = _TYPE_NAMES.get(m['got'], m['got'].lower())
        want = _TYPE_NAMES.get(m['want'], m['want'].lower())
        int_for_double = m['got'] == 'INTEGER' and m['want'] == 'DOUBLE'
        hint = f' (write {m["value"]}.0)' if int_for_double else ''
        return _one_line(f'parameter {m["name"]}: {m["value"]} is {got}, the parameter takes '
                         f'{want}{hint}')
    if isinstance(exc, InvalidParameterValueException) and (m := _VALUE.search(text)):
        reason = m['reason']
        if r := _RANGE.match(reason):
            reason = f'the value must lie in [{r["lo"]}, {r["hi"]}]'
        return _one_line(f'parameter {m["name"]} = {m["value"]} rejected: {reason}')
    if isinstance(exc, ParameterUninitializedException) and (m := _UNINIT.search(text)):
        return (f'parameter {m["name"]} has no value (an empty list [] has no type); give it '
                f'a value of its declared type (see --help)')
    if isinstance(exc, ParameterException):
        return _one_line(f'parameter error: {text}')
    if type(exc).__name__ == 'RCLError':
        return _one_line('cannot start: ' + _RCL_LOCATION.sub('', text))
    return None


def ros_args_values(args: Sequence[str] | None, *flags: str) -> list[str]:
    """The values following any of ``flags`` among the ROS arguments of ``args``."""
    args = list(args or [])
    out: list[str] = []
    in_ros = False
    for i, a in enumerate(args):
        if a == '--ros-args':
            in_ros = True
        elif a == '--':
            in_ros = False
        elif in_ros and a in flags and i + 1 < len(args):
            out.append(args[i + 1])
    return out


def check_ros_args(args: Sequence[str] | None) -> None:
    """Raise :class:`RosArgsError` naming the argument if a ``-p`` is not ``NAME:=VALUE`` or a
    ``--params-file`` is missing or not YAML (before rcl, which logs a line of its own)."""
    import yaml

    for rule in ros_args_values(args, '-p', '--param'):
        if ':=' not in rule or not rule.split(':=', 1)[0].strip():
            raise RosArgsError(f'-p {rule}: a parameter override is NAME:=VALUE, e.g. '
                               f'-p xi1:=3.0')
    for name in ros_args_values(args, '--params-file'):
        path = Path(name)
        if not path.is_file():
            raise RosArgsError(f'parameters file {name}: no such file or directory')
        try:
            doc = yaml.safe_load(path.read_text(encoding='utf-8'))
        except OSError as exc:
            raise RosArgsError(f'cannot read parameters file {name}: {exc.strerror}') from None
        except yaml.YAMLError as exc:
            mark = getattr(exc, 'problem_mark', None)
            where = f' (line {mark.line + 1}, column {mark.column + 1})' if mark else ''
            problem = getattr(exc, 'problem', None) or str(exc)
            raise RosArgsError(f'parameters file {name} is not valid YAML: '
                              f'{_one_line(problem)}{where}') from None
        if not isinstance(doc, dict):
            raise RosArgsError(f'parameters file {name} must map node names to '
                              f'ros__parameters, got {type(doc).__name__}')
