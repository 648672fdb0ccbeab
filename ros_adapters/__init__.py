"""ros_adapters"""
