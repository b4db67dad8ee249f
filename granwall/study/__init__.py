"""granwall.study"""
