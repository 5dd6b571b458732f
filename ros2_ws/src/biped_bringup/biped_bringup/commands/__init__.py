"""The verbs of ``biped``: each module declares its arguments beside its handler."""
