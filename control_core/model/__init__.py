"""control_core/model"""
