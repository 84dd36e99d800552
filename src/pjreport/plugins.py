"""Plugin loading and the typed façade over the hooks.

Plugins load only from installed entry points of the group ``pjreport`` (built-ins
included). Environment controls:

* ``PJREPORT_DISABLE_PLUGINS=a,b`` blocks plugins by entry-point name;
* ``PJREPORT_LOAD_PLUGINS=a,b`` loads only those (empty string: none; for tests);
* ``PJREPORT_TRACE_PLUGINS=1`` writes every hook call to stderr.
"""
from __future__ import annotations

import os
import sys
from dataclasses import dataclass, field
from importlib import metadata
from typing import Any

import pluggy

from pjreport import hookspecs
from pjreport.contracts import KINDS
from pjreport.errors import InputError, PluginError

ENTRY_POINT_GROUP = "pjreport"

HOOK_OF_KIND = {
    "normal_force": "pjreport_normal_force_models",
    "face_pressure": "pjreport_face_pressure_models",
    "friction_table": "pjreport_friction_table_models",
    "deviation": "pjreport_deviation_models",
    "check": "pjreport_check_models",
    "comparator": "pjreport_comparator_models",
    "effect": "pjreport_effect_models",
    "report_section": "pjreport_report_section_models",
}
REQUIRED_ATTRS = ("id", "version", "title", "provenance", "provisional", "Options")


@dataclass
class PluginInfo:
    name: str  # entry-point name
    module: str
    distribution: str
    version: str
    models: dict[str, list[str]] = field(default_factory=dict)  # kind -> ids


@dataclass
class Registry:
    """Models by kind and id, plus where each came from."""

    pm: pluggy.PluginManager
    models: dict[str, dict[str, Any]]  # kind -> id -> model
    owner: dict[tuple[str, str], str]  # (kind, id) -> plugin name
    plugins: list[PluginInfo]
    project_sections: dict[str, type]

    def get(self, kind: str, model_id: str, key_path: str):
        try:
            return self.models[kind][model_id]
        except KeyError:
            known = ", ".join(sorted(self.models.get(kind, {}))) or "none installed"
            raise InputError(f"{key_path}: unknown {kind} model {model_id!r} (available: {known})",
                             hint="`pjreport plugins` lists the installed models") from None

    def plugin_versions(self) -> dict[str, str]:
        return {p.name: p.version for p in self.plugins}

    def model_provenance(self, kind: str, model_id: str) -> dict[str, Any]:
        m = self.models[kind][model_id]
        plugin = self.owner[(kind, model_id)]
        return {"id": m.id, "kind": kind, "title": m.title, "version": m.version, "plugin": plugin,
                "provenance": m.provenance, "provisional": bool(m.provisional)}


def _split_env(name: str) -> list[str] | None:
    raw = os.environ.get(name)
    if raw is None:
        return None
    return [s.strip() for s in raw.split(",") if s.strip()]


def _entry_points():
    return sorted(metadata.entry_points(group=ENTRY_POINT_GROUP), key=lambda ep: ep.name)


def _trace_to_stderr(pm: pluggy.PluginManager) -> None:
    def before(hook_name, hook_impls, kwargs):
        names = ", ".join(pm.get_name(i.plugin) or "?" for i in hook_impls)
        print(f"[pjreport trace] {hook_name}({', '.join(kwargs)}) -> {names}", file=sys.stderr)

    def after(outcome, hook_name, hook_impls, kwargs):
        exc = outcome.exception
        if exc is not None:
            print(f"[pjreport trace] {hook_name} raised {type(exc).__name__}: {exc}", file=sys.stderr)

    pm.add_hookcall_monitoring(before, after)


def create_plugin_manager(extra_plugins: list[tuple[str, Any]] | None = None) -> tuple[pluggy.PluginManager, list[PluginInfo]]:
    """Load the installed entry points (minus blocked ones) and any ``extra_plugins`` (tests)."""
    pm = pluggy.PluginManager(hookspecs.PROJECT_NAME)
    pm.add_hookspecs(hookspecs)
    disabled = set(_split_env("PJREPORT_DISABLE_PLUGINS") or [])
    allow = _split_env("PJREPORT_LOAD_PLUGINS")
    infos: list[PluginInfo] = []
    for ep in _entry_points():
        if ep.name in disabled or (allow is not None and ep.name not in allow):
            pm.set_blocked(ep.name)
            continue
        if pm.get_plugin(ep.name) is not None or pm.is_blocked(ep.name):
            continue
        try:
            plugin = ep.load()
        except Exception as exc:  # any import failure of third-party code
            raise PluginError(f"plugin {ep.name!r} ({ep.value}) failed to load: {type(exc).__name__}: {exc}",
                              hint=f"disable it with PJREPORT_DISABLE_PLUGINS={ep.name}") from exc
        _register(pm, ep.name, plugin)
        dist = ep.dist
        infos.append(PluginInfo(ep.name, ep.value, dist.name if dist else "?", dist.version if dist else "?"))
    for name, plugin in extra_plugins or []:
        _register(pm, name, plugin)
        infos.append(PluginInfo(name, getattr(plugin, "__name__", repr(plugin)), "(registered in process)", "0"))
    try:
        pm.check_pending()
    except pluggy.PluginValidationError as exc:
        raise PluginError(f"plugin {pm.get_name(exc.plugin)!r}: {exc}") from exc
    if os.environ.get("PJREPORT_TRACE_PLUGINS") == "1":
        _trace_to_stderr(pm)
    return pm, infos


def _register(pm: pluggy.PluginManager, name: str, plugin: Any) -> None:
    try:
        pm.register(plugin, name=name)
    except pluggy.PluginValidationError as exc:
        raise PluginError(f"plugin {name!r} is invalid: {exc}") from exc
    except ValueError as exc:
        raise PluginError(f"plugin {name!r} could not be registered: {exc}") from exc


def _validate_model(kind: str, model: Any, plugin_name: str) -> None:
    missing = [a for a in REQUIRED_ATTRS if not hasattr(model, a)]
    protocol = KINDS[kind]
    if missing or not isinstance(model, protocol):
        what = f"missing {', '.join(missing)}" if missing else f"does not satisfy {protocol.__name__}"
        raise PluginError(f"plugin {plugin_name!r}: {kind} model {getattr(model, 'id', model)!r} {what}")


def _collect(pm: pluggy.PluginManager, infos: list[PluginInfo]) -> Registry:
    by_name = {p.name: p for p in infos}
    models: dict[str, dict[str, Any]] = {k: {} for k in HOOK_OF_KIND}
    owner: dict[tuple[str, str], str] = {}
    for kind, hook_name in HOOK_OF_KIND.items():
        hook = getattr(pm.hook, hook_name)
        for impl in hook.get_hookimpls():
            plugin_name = pm.get_name(impl.plugin)
            try:
                contributed = impl.function() or []
            except Exception as exc:
                raise PluginError(f"plugin {plugin_name!r}: {hook_name}() raised {type(exc).__name__}: {exc}") from exc
            for model in contributed:
                _validate_model(kind, model, plugin_name)
                if model.id in models[kind]:
                    other = owner[(kind, model.id)]
                    raise PluginError(f"{kind} model id {model.id!r} is provided by both {other!r} and {plugin_name!r}")
                models[kind][model.id] = model
                owner[(kind, model.id)] = plugin_name
                by_name[plugin_name].models.setdefault(kind, []).append(model.id)
    sections: dict[str, type] = {}
    for impl in pm.hook.pjreport_project_sections.get_hookimpls():
        for key, section_model in (impl.function() or {}).items():
            if key in sections:
                raise PluginError(f"project section [{key}] is defined by two plugins")
            sections[key] = section_model
    return Registry(pm, models, owner, infos, sections)


_CACHED: Registry | None = None


def load_registry(extra_plugins: list[tuple[str, Any]] | None = None, *, fresh: bool = False) -> Registry:
    """The process-wide registry (rebuilt when ``fresh`` or when extra plugins are given)."""
    global _CACHED
    if _CACHED is not None and not fresh and not extra_plugins:
        return _CACHED
    pm, infos = create_plugin_manager(extra_plugins)
    registry = _collect(pm, infos)
    if not extra_plugins:
        _CACHED = registry
    return registry
