"""Registration specs: what a plugin hands back from a ``tslp_register_*`` hook.

A spec names one component, says in one line what it is for, and says how to build it. The
factory may be a callable or a lazy ``"module:attribute"`` string, so that registering a plugin
imports nothing heavy (torch is imported only when the GQ-CNN prior is actually built).
"""

from __future__ import annotations

import importlib
import inspect
import re
from dataclasses import dataclass, field
from typing import Any, Callable, ClassVar

from tslp_core.errors import PluginError

_NAME = re.compile(r"^[a-z0-9][a-z0-9_.\-]*$")
_OPTION_NAME = re.compile(r"^[a-z0-9][a-z0-9_\-]*$")  # no '.': PLUGIN.NAME splits at the last one


@dataclass(frozen=True)
class ComponentSpec:
    """Base of every spec: a unique ``name`` within its kind, a ``factory``, a one-line ``help``.

    ``plugin`` is filled in by the registry with the name of the plugin that registered it.
    """

    kind: ClassVar[str] = "component"

    name: str
    factory: Callable[..., Any] | str
    help: str
    defaults: dict[str, Any] = field(default_factory=dict)
    plugin: str = ""

    def __post_init__(self) -> None:
        name = str(self.name).strip().lower()
        if not _NAME.match(name):
            raise PluginError(
                f"invalid {self.kind} name {self.name!r}: use lower-case letters, digits, '-', '_' or '.'"
            )
        object.__setattr__(self, "name", name)
        if not isinstance(self.help, str) or not self.help.strip():
            raise PluginError(f"{self.kind} {name!r} has no help text: give a one-line description")

    def resolve_factory(self) -> Callable[..., Any]:
        """The factory as a callable, importing a lazy ``"module:attribute"`` reference."""
        if callable(self.factory):
            return self.factory
        module_name, _, attribute = self.factory.partition(":")
        try:
            target: Any = importlib.import_module(module_name)
            for part in attribute.split("."):
                target = getattr(target, part)
        except (ImportError, AttributeError) as exc:
            raise PluginError(
                f"{self.kind} {self.name!r} from plugin {self.plugin!r}: cannot import factory "
                f"{self.factory!r} ({type(exc).__name__}: {exc})"
            ) from exc
        return target

    def parameters(self) -> list[str]:
        """Names of the keyword parameters a user may set (``name:key=value``)."""
        return list(self._defaults())

    def parameter_info(self) -> list[dict[str, Any]]:
        """Every parameter a user may set: its name, type (the annotation, else the default's
        type), default and one-line help (the factory's ``:param name:`` docstring line), as
        ``tslp plugins -v`` and ``--json`` list them."""
        factory = self.resolve_factory()
        signature = inspect.signature(factory)
        described = parameter_help(factory)
        info = []
        for name, default in self._defaults().items():
            annotation = signature.parameters[name].annotation
            if annotation is inspect.Parameter.empty:
                kind = "any" if default is None else type(default).__name__
            else:
                kind = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
            shown = default if default is None or isinstance(default, (bool, int, float, str)) else repr(default)
            info.append({"name": name, "type": kind, "default": self.defaults.get(name, shown),
                         "help": described.get(name, "")})
        return info

    def _defaults(self) -> dict[str, Any]:
        signature = inspect.signature(self.resolve_factory())
        return {
            p.name: p.default
            for p in signature.parameters.values()
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD) and p.default is not p.empty
        }

    def _checked(self, params: dict[str, Any]) -> dict[str, Any]:
        """``params`` converted to the scalar type each parameter declares (its annotation, else
        its default's type): ``S=abc`` or ``n_trials=2.5`` is a one-line error here rather than a
        TypeError deep inside the component; a number given for a text parameter becomes text."""
        signature = inspect.signature(self.resolve_factory())
        checked = {}
        for key, value in params.items():
            parameter = signature.parameters[key]
            wanted = scalar_type(parameter.annotation, parameter.default)
            checked[key] = _convert(value, wanted, f"{self.kind} {self.name!r}: parameter {key}")
        return checked

    def build(self, *args: Any, **params: Any) -> Any:
        """Call the factory with the spec's defaults overridden by ``params`` (checked first)."""
        factory = self.resolve_factory()
        defaults = self._defaults()
        unknown = sorted(set(params) - set(defaults))
        if unknown:
            choices = ", ".join(defaults) or "none"
            raise PluginError(
                f"{self.kind} {self.name!r} has no parameter {', '.join(map(repr, unknown))}; "
                f"parameters: {choices} (tslp plugins -v describes them)"
            )
        return factory(*args, **{**self.defaults, **self._checked(params)})


@dataclass(frozen=True)
class PolicySpec(ComponentSpec):
    """A bandit policy. ``uses_truth`` marks a policy that may see the hidden p (the oracle)."""

    kind: ClassVar[str] = "policy"
    uses_truth: bool = False


@dataclass(frozen=True)
class SamplerSpec(ComponentSpec):
    """A grasp sampler; its factory takes the gripper as first argument."""

    kind: ClassVar[str] = "sampler"


@dataclass(frozen=True)
class PriorSpec(ComponentSpec):
    """A prior model giving P(success) for grasps on an observation."""

    kind: ClassVar[str] = "prior"


@dataclass(frozen=True)
class OracleSpec(ComponentSpec):
    """A quality oracle; its factory takes the gripper as first argument."""

    kind: ClassVar[str] = "oracle"


@dataclass(frozen=True)
class GripperSpec(ComponentSpec):
    """A gripper (hand geometry and contact model)."""

    kind: ClassVar[str] = "gripper"


@dataclass(frozen=True)
class ObjectSourceSpec(ComponentSpec):
    """A source of object meshes (a dataset, a folder ...)."""

    kind: ClassVar[str] = "object-source"


@dataclass(frozen=True)
class OptionSpec:
    """An option of a plugin (for its event hooks), set with ``--plugin-option PLUGIN.NAME=VALUE``.

    ``type`` is bool, int, float or str; None takes the default's type (anything, when the
    default is None). The value reaches every hook as ``experiment.options[PLUGIN][NAME]``.
    """

    name: str
    default: Any
    help: str
    type: type | None = None

    def __post_init__(self) -> None:
        if not _OPTION_NAME.match(str(self.name)):
            raise PluginError(f"invalid option name {self.name!r}: use lower-case letters, digits, '-' or '_'")
        if not isinstance(self.help, str) or not self.help.strip():
            raise PluginError(f"option {self.name!r} has no help text: give a one-line description")
        if self.type not in (None, bool, int, float, str):
            raise PluginError(f"option {self.name!r}: type must be bool, int, float, str or None, got {self.type!r}")

    @property
    def value_type(self) -> type | None:
        """The type values are converted to: ``type``, else the default's (None: anything)."""
        return self.type or scalar_type(inspect.Parameter.empty, self.default)

    def convert(self, value: Any, plugin: str) -> Any:
        """``value`` as this option's type, or a one-line PluginError naming the option."""
        return _convert(value, self.value_type, f"plugin option {plugin}.{self.name}")


SPEC_KINDS: dict[str, type[ComponentSpec]] = {
    cls.kind: cls for cls in (PolicySpec, SamplerSpec, PriorSpec, OracleSpec, GripperSpec, ObjectSourceSpec)
}


_SCALARS: dict[str, type] = {"bool": bool, "int": int, "float": float, "str": str}


def scalar_type(annotation: Any, default: Any) -> type | None:
    """The scalar type a parameter takes, or None when it takes anything.

    From the annotation when there is one (``float | None`` -> float, ``int | float`` -> float,
    ``str | os.PathLike[str] | None`` -> str), else from the default's type.
    """
    if annotation is inspect.Parameter.empty:
        return None if default is None else _SCALARS.get(type(default).__name__)
    text = annotation if isinstance(annotation, str) else getattr(annotation, "__name__", str(annotation))
    names = {part.strip() for part in text.split("|")} - {"None"}
    scalars = {name for name in names if name in _SCALARS}
    if scalars == {"int", "float"}:
        return float
    if "str" in scalars:
        return str
    if len(scalars) == 1 and scalars == names:
        return _SCALARS[scalars.pop()]
    return None


def _convert(value: Any, wanted: type | None, what: str) -> Any:
    """``value`` as a ``wanted`` (checked), or a one-line PluginError naming ``what``."""
    if wanted is None or value is None:
        return value
    if wanted is bool:
        if isinstance(value, bool):
            return value
        raise PluginError(f"{what} must be true or false, got {value!r}")
    if wanted is str:
        return value if isinstance(value, str) else str(value).lower() if isinstance(value, bool) else str(value)
    number = _as_number(value)
    if number is None:
        raise PluginError(f"{what} must be {'an integer' if wanted is int else 'a number'}, got {value!r}")
    if wanted is int:
        if not float(number).is_integer():
            raise PluginError(f"{what} must be an integer, got {value!r}")
        return int(number)
    return number


def _as_number(value: Any) -> int | float | None:
    """A real number as given (an int stays an int), a string that reads as one, else None."""
    if isinstance(value, bool):
        return None
    if isinstance(value, (int, float)):
        return value
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


_PARAM_LINE = re.compile(r"^\s*:param\s+(\w+):\s*(.*)$")


def parameter_help(factory: Callable[..., Any]) -> dict[str, str]:
    """``{name: help}`` from the factory's ``:param name: help`` docstring lines (a class's own
    docstring and its ``__init__``'s, then its bases' for what they leave out; a
    ``functools.partial``'s function's). A help text may run on over continuation lines; it ends
    at a blank line or the next field."""
    target = getattr(factory, "func", factory)
    owners = [c for c in inspect.getmro(target) if c is not object] if inspect.isclass(target) else [target]
    docs = []
    for owner in owners:
        docs.append(owner.__dict__.get("__doc__") if inspect.isclass(owner) else owner.__doc__)
        if inspect.isclass(owner) and "__init__" in owner.__dict__:
            docs.append(owner.__dict__["__init__"].__doc__)
    described: dict[str, str] = {}
    for doc in docs:
        found: dict[str, str] = {}
        current = None
        for line in inspect.cleandoc(doc or "").splitlines():
            match = _PARAM_LINE.match(line)
            if match:
                current = match.group(1)
                found[current] = match.group(2).strip()
            elif current and line.strip() and not line.lstrip().startswith(":"):
                found[current] += " " + line.strip()
            else:
                current = None
        described = {**found, **described}  # what a class says itself wins over its bases
    return described


def _parse_value(text: str) -> Any:
    if len(text) >= 2 and text[0] == text[-1] and text[0] in QUOTES:
        return text[1:-1]  # quoted: a string as it stands (a path holding ',' or ':')
    for convert in (int, float):
        try:
            return convert(text)
        except ValueError:
            pass
    return {"true": True, "false": False}.get(text.lower(), text)


QUOTES = "'\""


def split_outside_quotes(text: str, separator: str = ",") -> list[str]:
    """``text`` split at every ``separator`` that is not inside '...' or "..."."""
    parts, current, quote = [], [], ""
    for char in text:
        if quote:
            quote = "" if char == quote else quote
        elif char in QUOTES:
            quote = char
        elif char == separator:
            parts.append("".join(current))
            current = []
            continue
        current.append(char)
    if quote:
        raise PluginError(f"unclosed quote {quote} in {text!r}: close it, as in model_path=\"/data/a,b.pt\"")
    parts.append("".join(current))
    return parts


def is_parameter(item: str) -> bool:
    """``key=value`` with no component name in front (a name never holds '=')."""
    key, equals, _ = item.partition("=")
    return bool(equals) and ":" not in key


def split_references(text: str) -> list[str]:
    """A comma-separated list of references, each with any number of parameters:
    ``"epsilon-greedy:epsilon=0.1,S=5,greedy"`` -> ``["epsilon-greedy:epsilon=0.1,S=5", "greedy"]``.

    An item ``key=value`` continues the reference before it; values holding ',' or ':' are
    quoted (``gqcnn:model_path="/data/run 1,2/model.pt"``). Empty items are kept (as ``""``), so
    that the caller can point at a stray comma.
    """
    references: list[str] = []
    for item in (part.strip() for part in split_outside_quotes(text)):
        if item and is_parameter(item) and references and references[-1]:
            references[-1] += "," + item
        else:
            references.append(item)
    return references


def format_reference(name: str, params: dict[str, Any]) -> str:
    """The reference that :func:`parse_reference` reads back as ``(name, params)``."""
    if not params:
        return name

    def text(value: Any) -> str:
        plain = str(value).lower() if isinstance(value, bool) else str(value)
        needs_quotes = isinstance(value, str) and (any(c in plain for c in ",:=" + QUOTES) or _parse_value(plain) != plain)
        quote = "'" if '"' in plain else '"'
        return f"{quote}{plain}{quote}" if needs_quotes else plain

    return f"{name}:" + ",".join(f"{key}={text(value)}" for key, value in params.items())


def canonical_reference(text: str) -> str:
    """One spelling per component: parameters in name order (``ts:b=1,a=2`` -> ``ts:a=2,b=1``),
    so that a policy's random stream does not depend on the order its parameters were typed."""
    name, params = parse_reference(text)
    return format_reference(name, dict(sorted(params.items())))


def parse_plugin_option(text: str) -> tuple[str, str, Any]:
    """``"example.csv=out/run.csv"`` -> ``("example", "csv", "out/run.csv")``; the value is read
    like a component parameter's (numbers, true/false, quotes)."""
    target, equals, value = text.partition("=")
    plugin, dot, name = target.strip().rpartition(".")
    if not (equals and dot and plugin and name):
        raise PluginError(f"cannot read plugin option {text!r}: write PLUGIN.NAME=VALUE (tslp plugins -v lists them)")
    return plugin, name.strip().lower(), _parse_value(value.strip())


def parse_reference(text: str) -> tuple[str, dict[str, Any]]:
    """Split a component reference ``"name:key=value,key=value"`` into name and parameters.

    ``"ts:S=20"`` -> ``("ts", {"S": 20})``; a bare name has no parameters; a quoted value is a
    string kept as it is (``gqcnn:model_path="/a:b/c,d.pt"``).
    """
    name, _, rest = text.strip().partition(":")
    params: dict[str, Any] = {}
    for item in filter(None, (part.strip() for part in split_outside_quotes(rest))):
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise PluginError(f"cannot read parameter {item!r} in {text!r}: write name:key=value,key=value")
        params[key.strip()] = _parse_value(value.strip())
    return name.strip(), params
