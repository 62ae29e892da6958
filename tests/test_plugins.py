"""The plugin system: built-ins via entry points, misspelled hooks rejected, plugins can be disabled."""

from __future__ import annotations

import json

import pytest

from arto_exec.cli import main
from arto_exec.plugins import PluginError, Plugins, hookimpl

TYPES = {"button", "switch", "knob", "flap", "ldg", "speedbrake"}


def test_builtin_component_types_come_from_entry_points():
    plugins = Plugins()
    assert set(plugins.component_types) == TYPES
    names = {p["name"] for p in plugins.describe()}
    assert TYPES <= names  # registered under their entry-point names, like any third-party plugin


def test_plugins_json_lists_actions_classes_and_faults(capsys):
    assert main(["plugins", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    types = {t["name"]: t for t in data["component_types"]}
    assert set(types) == TYPES
    knob = types["knob"]
    assert "rotate" in knob["actions"] and knob["classes"]["4"].startswith("overturned")
    assert knob["faults"]["overturn_1_2"] == 4 and knob["faults"]["protective_stop"] == -1
    assert types["ldg"]["classes"]["3"] == "correct, released gently"
    assert all({"name", "actions", "classes", "faults"} <= set(t) for t in types.values())


def test_misspelled_hook_is_rejected():
    class Typo:
        @hookimpl
        def arto_component_type(self):  # missing the final "s"
            return []

    plugins = Plugins()
    with pytest.raises(PluginError, match="unknown hook"):
        plugins.register(Typo(), "typo")
    assert not plugins.pm.has_plugin("typo")


def test_duplicate_component_type_is_an_error():
    from arto_components.button import Button

    class Again:
        @hookimpl
        def arto_component_types(self):
            return [Button()]

    plugins = Plugins()
    plugins.register(Again(), "again")
    with pytest.raises(PluginError, match="provided by both"):
        plugins.component_types


def test_plugin_can_be_disabled_by_env(monkeypatch):
    monkeypatch.setenv("ARTO_DISABLE_PLUGINS", "knob, ldg")
    assert set(Plugins().component_types) == TYPES - {"knob", "ldg"}


def test_schema_command_includes_plugin_parts(capsys):
    assert main(["schema", "cockpit"]) == 0
    schema = json.loads(capsys.readouterr().out)
    item = schema["properties"]["components"]["items"]
    assert set(item["properties"]["type"]["enum"]) == TYPES
    assert len(item["allOf"]) == len(TYPES)
    assert main(["schema", "procedure"]) == 0
    schema = json.loads(capsys.readouterr().out)
    assert {"press", "toggle", "rotate", "set"} <= set(schema["properties"]["steps"]["items"]["properties"]["action"]["enum"])
