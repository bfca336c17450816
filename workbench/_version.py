"""The workbench's version. Modules inside the package import it from here, never from the top
package ``workbench`` (whose ``__init__`` may re-export the public API and would close a circle)."""

__version__ = "0.1.0"
