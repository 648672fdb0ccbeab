"""graph_tools/recording"""
