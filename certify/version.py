"""The version of certify, in a module of its own so that any layer can read it without importing the
package root (whose functions import the pipeline)."""

__version__ = "0.1.0"
