"""MJCF and mesh assets, installed as ``tooltransfer_env.models`` (see ``assets.py``)."""
