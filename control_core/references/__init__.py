"""control_core/references"""
