"""The syntax of Stage world files: tokens, statements, ``define`` macros and ``include``.

A world file is a list of statements: ``keyword value`` properties (a value is a number, a
quoted string or a ``[ ... ]`` tuple), ``type ( ... )`` model instances with nested
properties and models, ``define name base ( ... )`` macros that derive a new type from an
existing one, and ``include "file"``. Comments run from ``#`` to the end of the line.

This module knows nothing of what the keywords mean (world.py reads them): it turns a file
into entities with their properties, resolves each instance through its chain of macros,
and reads property values as numbers, poses, flags and strings, with the file and line of
any error.
"""
from __future__ import annotations

import math
import os
import re
from typing import Callable, Dict, FrozenSet, List, NamedTuple, Optional, Tuple

from lab3_0036465831.errors import Lab3Error
from lab3_0036465831.geometry import Pose2D

# Stage's built-in model types ('sensor' is the ranger's nested sensor block).
MODEL_TYPES = ('model', 'position', 'ranger', 'laser', 'camera', 'fiducial', 'blobfinder',
               'gripper', 'actuator', 'blinkenlight', 'lightindicator', 'bumper')
# Entities nested in models that are not models: a ranger's 'sensor', and 'block', a
# polygon of a model's body (Stage's pioneer.inc, sick.inc). A world may define its own
# 'block' (stage_ros's willow worlds do: ``define block model``); a definition wins.
PART_ENTITIES = ('sensor', 'block')

_TOKEN_RE = re.compile(r'''
    (?P<space>[ \t\r\f\v]+)
  | (?P<newline>\n)
  | (?P<comment>\#[^\n]*)
  | (?P<string>"[^"\n]*")
  | (?P<badstring>"[^"\n]*)
  | (?P<punct>[()\[\]])
  | (?P<word>[^\s()\[\]"\#]+(?:\[\d+\])?)
''', re.VERBOSE)


class Entity:
    """A ``type ( ... )`` block: its properties (token lists with their line) and children."""

    def __init__(self, kind: str, line: int, path: str):
        self.kind = kind
        self.line = line
        self.path = path
        self.props: Dict[str, Tuple[List[str], int]] = {}
        self.children: List['Entity'] = []


class Macro(NamedTuple):
    """A ``define NAME BASE ( ... )``: the type it derives from and its body."""

    base: str
    body: Entity


class Parser:
    """Recursive-descent parser over the token stream of one file and its includes."""

    def __init__(self, path: str, depth: int = 0):
        self.path = path
        if depth > 8:
            raise Lab3Error('%s: includes nested too deeply (an include loop?)' % path)
        try:
            with open(path, 'r', encoding='utf-8', errors='replace') as handle:
                text = handle.read()
        except OSError as err:
            raise Lab3Error('cannot read world file %s: %s' % (path, err.strerror)) from err
        self.tokens = _tokenize(text, path)
        self.position = 0
        self.depth = depth

    def _peek(self, offset: int = 0) -> Optional[Tuple[str, str, int]]:
        index = self.position + offset
        return self.tokens[index] if index < len(self.tokens) else None

    def _take(self) -> Tuple[str, str, int]:
        token = self.tokens[self.position]
        self.position += 1
        return token

    def _error(self, line: int, message: str) -> Lab3Error:
        return Lab3Error('%s:%d: %s' % (self.path, line, message))

    def parse_top(self, top: Entity, macros: Dict[str, Macro]) -> None:
        """Parse the whole file into ``top`` (properties, entities) and ``macros``."""
        while self._peek() is not None:
            kind, text, line = self._peek()
            if kind == 'word' and text == 'define':
                self._parse_define(macros)
            elif kind == 'word' and text == 'include':
                self._take()
                target = self._peek()
                if target is None or target[0] != 'string':
                    raise self._error(line, 'include needs a quoted file name')
                self._take()
                name = target[1][1:-1]
                include_path = name if os.path.isabs(name) else os.path.join(
                    os.path.dirname(self.path), name)
                Parser(include_path, self.depth + 1).parse_top(top, macros)
            else:
                self._parse_statement(top)

    def _parse_define(self, macros: Dict[str, Macro]) -> None:
        _, _, line = self._take()
        name = self._peek()
        base = self._peek(1)
        opening = self._peek(2)
        if (name is None or base is None or opening is None or name[0] != 'word'
                or base[0] != 'word' or opening[1] != '('):
            raise self._error(line, 'define needs: define NAME BASE ( ... )')
        self.position += 3
        body = Entity(name[1], line, self.path)
        self._parse_body(body, line)
        macros[name[1]] = Macro(base[1], body)

    def _parse_statement(self, parent: Entity) -> None:
        kind, text, line = self._take()
        if kind != 'word':
            raise self._error(line, 'unexpected %r (a keyword or a model type was expected)'
                              % text)
        following = self._peek()
        if following is None:
            raise self._error(line, '%r has no value' % text)
        if following[1] == '(':
            self._take()
            child = Entity(text, line, self.path)
            self._parse_body(child, line)
            parent.children.append(child)
            return
        if following[1] == '[':
            self._take()
            values = []
            while True:
                token = self._peek()
                if token is None:
                    raise self._error(line, 'unclosed [ in the value of %r' % text)
                self._take()
                if token[1] == ']':
                    break
                if token[0] == 'punct':
                    raise self._error(token[2], 'unexpected %r inside [ ... ] of %r'
                                      % (token[1], text))
                values.append(token[1])
            parent.props[text] = (values, line)
            return
        if following[0] == 'punct':
            raise self._error(line, 'unexpected %r after %r' % (following[1], text))
        self._take()
        parent.props[text] = ([following[1]], line)

    def _parse_body(self, entity: Entity, line: int) -> None:
        while True:
            token = self._peek()
            if token is None:
                raise self._error(line, 'unclosed ( of %r (missing ")")' % entity.kind)
            if token[1] == ')':
                self._take()
                return
            if token[0] == 'word' and token[1] in ('define', 'include'):
                raise self._error(token[2], '%s is only allowed at the top level' % token[1])
            self._parse_statement(entity)


def _tokenize(text: str, path: str) -> List[Tuple[str, str, int]]:
    tokens = []
    line = 1
    position = 0
    while position < len(text):
        match = _TOKEN_RE.match(text, position)
        if match is None:  # pragma: no cover - every character matches some branch
            raise Lab3Error('%s:%d: cannot read %r' % (path, line, text[position]))
        kind = match.lastgroup
        value = match.group()
        if kind == 'badstring':
            raise Lab3Error('%s:%d: unterminated string %s' % (path, line, value))
        if kind == 'newline':
            line += 1
        elif kind in ('string', 'punct', 'word'):
            tokens.append((kind, value, line))
        position = match.end()
    return tokens


class Resolved(NamedTuple):
    """An instance with its macro chain applied."""

    base_type: str
    name: str
    props: Dict[str, Tuple[List[str], int]]
    children: List[Entity]
    line: int
    path: str


def resolve(entity: Entity, macros: Dict[str, Macro]) -> Resolved:
    """Apply an instance's chain of macros: base first, the instance's own values last.

    Raises:
        Lab3Error: the type is neither Stage's nor defined, or a define derives from itself.
    """
    chain = []
    kind = entity.kind
    seen = set()
    while kind not in MODEL_TYPES and (kind not in PART_ENTITIES
                                       or (kind == 'block' and kind in macros)):
        if kind not in macros:
            raise Lab3Error('%s:%d: unknown model type %r (neither a Stage type nor defined'
                            ' with define)' % (entity.path, entity.line, kind))
        if kind in seen:
            raise Lab3Error('%s:%d: define %r derives from itself'
                            % (entity.path, entity.line, kind))
        seen.add(kind)
        chain.append(macros[kind].body)
        kind = macros[kind].base
    props: Dict[str, Tuple[List[str], int]] = {}
    children: List[Entity] = []
    for body in reversed(chain):
        props.update(body.props)
        children.extend(body.children)
    props.update(entity.props)
    children.extend(entity.children)
    return Resolved(kind, entity.kind, props, children, entity.line, entity.path)


class Reader:
    """Typed access to resolved properties; reports keywords nobody read.

    Args:
        warn: called with each keyword that :meth:`unused` finds unread.
        silent: keywords never reported (they change nothing the caller simulates).
    """

    def __init__(self, warn: Callable[[str], None], silent: FrozenSet[str] = frozenset()):
        self._warn = warn
        self._silent = silent

    @staticmethod
    def numbers(resolved: Resolved, key: str, default: Tuple[float, ...],
                minimum_count: int = 1) -> Tuple[float, ...]:
        """Read a property as at least ``minimum_count`` finite numbers."""
        if key not in resolved.props:
            return default
        values, line = resolved.props[key]
        try:
            numbers = tuple(float(value) for value in values)
        except ValueError as err:
            raise Lab3Error('%s:%d: %s of %r must be numbers, got %s'
                            % (resolved.path, line, key, resolved.name,
                               ' '.join(values))) from err
        if len(numbers) < minimum_count or not all(math.isfinite(n) for n in numbers):
            raise Lab3Error('%s:%d: %s of %r needs %d finite numbers, got %s'
                            % (resolved.path, line, key, resolved.name, minimum_count,
                               ' '.join(values) or 'none'))
        return numbers

    def pose(self, resolved: Resolved, key: str = 'pose') -> Pose2D:
        """Read ``[x y z a]`` (Stage 4) or ``[x y a]`` (Stage 3) as a planar pose."""
        values = self.numbers(resolved, key, (0.0, 0.0, 0.0, 0.0), 3)
        yaw_deg = values[3] if len(values) >= 4 else values[2]
        return Pose2D(values[0], values[1], math.radians(yaw_deg))

    def pose_z(self, resolved: Resolved) -> float:
        """Read the z of ``pose [x y z a]`` (0 for Stage 3's ``[x y a]``)."""
        values = self.numbers(resolved, 'pose', (0.0, 0.0, 0.0, 0.0), 3)
        return values[2] if len(values) >= 4 else 0.0

    def size(self, resolved: Resolved, default: Tuple[float, float, float]
             ) -> Tuple[float, float, float]:
        """Read ``size [x y z]`` (z may be left out); x and y must be positive."""
        values = self.numbers(resolved, 'size', default, 2)
        size = (values[0], values[1], values[2] if len(values) > 2 else default[2])
        if size[0] <= 0.0 or size[1] <= 0.0:
            line = resolved.props['size'][1]
            raise Lab3Error('%s:%d: size of %r must be positive' % (resolved.path, line,
                                                                    resolved.name))
        return size

    def flag(self, resolved: Resolved, keys: Tuple[str, ...], default: bool) -> bool:
        """Read the first of ``keys`` present as a number; true when it is not 0."""
        for key in keys:
            if key in resolved.props:
                return self.numbers(resolved, key, (1.0,))[0] != 0.0
        return default

    def string(self, resolved: Resolved, key: str) -> Optional[str]:
        """Read a one-word property, quoted or not; None when absent."""
        if key not in resolved.props:
            return None
        values, line = resolved.props[key]
        if len(values) != 1:
            raise Lab3Error('%s:%d: %s of %r must be one string'
                            % (resolved.path, line, key, resolved.name))
        value = values[0]
        return value[1:-1] if value.startswith('"') else value

    def unused(self, resolved: Resolved, used: Tuple[str, ...]) -> None:
        """Report every keyword of ``resolved`` that is neither in ``used`` nor silent."""
        for key in resolved.props:
            if key not in used and key not in self._silent:
                self._warn(key)


def parse(path: str) -> Tuple[Entity, Dict[str, Macro]]:
    """Parse a world file and its includes.

    Returns:
        The top level (its properties and entities, in file order) and the macros by name.

    Raises:
        Lab3Error: a file is unreadable or its syntax is broken (with file and line).
    """
    top = Entity('world', 1, path)
    macros: Dict[str, Macro] = {}
    Parser(path).parse_top(top, macros)
    return top, macros
