"""graph_tools"""
