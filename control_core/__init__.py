"""control_core"""
