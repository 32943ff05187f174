"""ltlabs.report"""
