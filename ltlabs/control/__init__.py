"""ltlabs.control"""
