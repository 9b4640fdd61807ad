"""Exceptions shared by the fara packages."""

from __future__ import annotations


class FaraError(Exception):
    """Base class of every error the fara packages raise on purpose."""


class DomainError(FaraError, ValueError):
    """An input lies outside the domain an equation or a component is defined on."""
