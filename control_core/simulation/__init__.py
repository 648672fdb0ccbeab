"""control_core/simulation"""
