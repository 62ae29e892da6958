"""The one plugin manager: built-ins from a default list, third-party plugins from the ``arto_exec`` entry points.

The built-in component types are themselves entry points (``pyproject.toml``), loaded exactly as an external
plugin's would be. ``ARTO_DISABLE_PLUGINS=name1,name2`` (or ``--disable-plugin``) keeps named plugins out.
"""

from __future__ import annotations

import os
from functools import cached_property
from importlib import metadata
from typing import Any, Iterable

import pluggy

from . import hookspecs
from .components import ComponentType

hookimpl = pluggy.HookimplMarker("arto_exec")

# Core plugins that are part of arto_exec itself (not component types): robot backends, report writers,
# the default validator, the terminal progress display.
DEFAULT_PLUGINS: tuple[str, ...] = (
    "arto_exec.robot.backends",
    "arto_exec.report.writers",
    "arto_exec.learn.plugin",
)

ENTRY_POINT_GROUP = "arto_exec"


class PluginError(Exception):
    """A plugin is broken (misspelled hook, duplicate component type, import failure): a setup error."""


class Plugins:
    def __init__(self, disabled: Iterable[str] = (), *, load_entry_points: bool = True) -> None:
        env = os.environ.get("ARTO_DISABLE_PLUGINS", "")
        self.disabled = {d.strip() for d in env.split(",") if d.strip()} | set(disabled)
        self.pm = pluggy.PluginManager("arto_exec")
        self.pm.add_hookspecs(hookspecs)
        self.dists: dict[str, str] = {}  # plugin name -> "dist version"
        for modname in DEFAULT_PLUGINS:
            if modname in self.disabled:
                continue
            try:
                module = __import__(modname, fromlist=["_"])
            except ModuleNotFoundError as exc:
                if exc.name and modname.startswith(exc.name):
                    continue  # an optional built-in part not present in this build
                raise
            self.pm.register(module, name=modname)
            self.dists[modname] = f"arto-exec {_version()}"
        if load_entry_points:
            self._load_entry_points()
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as exc:
            raise PluginError(f"plugin {exc.plugin!r} implements an unknown hook: {exc}") from None

    def _load_entry_points(self) -> None:
        for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
            if ep.name in self.disabled or self.pm.has_plugin(ep.name):
                continue
            try:
                plugin = ep.load()
            except Exception as exc:  # a broken third-party plugin must not look like an arto-exec bug
                raise PluginError(f"plugin {ep.name!r} ({ep.value}) failed to load: {exc}") from None
            self.register(plugin, ep.name, dist=ep.dist)

    def register(self, plugin: Any, name: str, dist: Any = None) -> None:
        """Register a plugin object (what an entry point would load); used by tests and embedding code."""
        try:
            self.pm.register(plugin, name=name)
        except ValueError as exc:
            raise PluginError(f"plugin {name!r}: {exc}") from None
        try:
            self.pm.check_pending()
        except pluggy.PluginValidationError as exc:
            self.pm.unregister(name=name)
            raise PluginError(f"plugin {name!r} implements an unknown hook: {exc}") from None
        self.dists[name] = f"{dist.metadata['Name']} {dist.version}" if dist is not None else "unpackaged"
        self.__dict__.pop("component_types", None)
        self.__dict__.pop("backends", None)

    @property
    def hook(self) -> Any:
        return self.pm.hook

    @cached_property
    def component_types(self) -> dict[str, ComponentType]:
        out: dict[str, ComponentType] = {}
        owner: dict[str, str] = {}
        for impl in self.pm.hook.arto_component_types.get_hookimpls():
            for ct in impl.function() or []:
                if ct.name in out:
                    raise PluginError(
                        f"component type {ct.name!r} is provided by both {owner[ct.name]!r} and {impl.plugin_name!r}"
                    )
                out[ct.name] = ct
                owner[ct.name] = impl.plugin_name
        return out

    @cached_property
    def backends(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        for result in self.pm.hook.arto_robot_backends():
            for scheme, factory in (result or {}).items():
                if scheme in out:
                    raise PluginError(f"robot backend scheme {scheme!r} is provided twice")
                out[scheme] = factory
        return out

    def report_writers(self) -> list[Any]:
        return [w for ws in self.pm.hook.arto_report_writers() for w in (ws or [])]

    def validator_for(self, ct: ComponentType, model_dir: Any = None) -> Any:
        return self.pm.hook.arto_validator(component_type=ct, model_dir=model_dir)

    def describe(self) -> list[dict[str, Any]]:
        """Installed plugins with their hooks (and, for component types, their taxonomy), for ``arto-exec plugins``."""
        out = []
        types_by_plugin: dict[str, list[str]] = {}
        for impl in self.pm.hook.arto_component_types.get_hookimpls():
            types_by_plugin[impl.plugin_name] = [ct.name for ct in impl.function() or []]
        for name, plugin in self.pm.list_name_plugin():
            hooks = sorted(h.name for h in self.pm.get_hookcallers(plugin) or [])
            entry = {"name": name, "version": self.dists.get(name, "unknown"), "hooks": hooks}
            if name in types_by_plugin:
                entry["component_types"] = [self.component_types[t].describe() for t in types_by_plugin[name]]
            out.append(entry)
        return out


def _version() -> str:
    from . import __version__

    return __version__


_default: Plugins | None = None


def get_plugins(disabled: Iterable[str] = ()) -> Plugins:
    """The process-wide plugin manager (created on first use)."""
    global _default
    if _default is None or set(disabled) - _default.disabled:
        _default = Plugins(disabled)
    return _default


def reset_plugins() -> None:
    global _default
    _default = None
