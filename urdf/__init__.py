"""The robot descriptions shipped with wmm (installed as ``wmm._urdf``)."""
