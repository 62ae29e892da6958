"""The built-in component types of arto-exec, one module per type.

Each module is a plugin registered through the ``arto_exec`` entry-point group (see ``pyproject.toml``), exactly as
a third-party component type would be: it implements the ``arto_component_types`` hook.
"""
