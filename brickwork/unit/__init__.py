"""Unit builder: body (patch + offset + sides), connectors (tabs, swept notches), void, label."""
