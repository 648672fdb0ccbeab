"""control_core/control"""
