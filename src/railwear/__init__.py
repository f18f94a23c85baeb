"""railwear: two-scale wear simulation of railway wheels and rails.

The package follows Knothe's feedback loop (dynamics -> contact geometry -> contact
mechanics -> wear law -> surface update -> dynamics); each stage is one sub-package.
See the README's architecture section.
"""

__version__ = "0.1.0"
