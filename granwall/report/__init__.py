"""granwall.analysis"""
